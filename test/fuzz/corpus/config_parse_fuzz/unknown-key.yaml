sensors:
  - model: vlp16
    colour: red
