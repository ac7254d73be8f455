sensors: [
