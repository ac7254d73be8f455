# drivabled: the documented default configuration.
#
# Every key is shown with its default value; a key left out of your own file keeps this default, a key that
# is not listed here is an error. Units: metres (m), degrees (deg), seconds (s), bytes. Frame of the vehicle:
# x forward, y left, z up; origin on the ground below the rear axle unless you choose another.
# Keys marked [live] change on SIGHUP between two scans; every other change is refused on SIGHUP (the daemon
# logs which key needs a restart) and takes effect at the next start. Full reference: docs/configuration.md.

# Sensors (required, at least one). Each entry is one spinning LiDAR sending UDP packets.
sensors:
  - id: "sensor0"                # free name for logs and status; default "sensor<N>", N = position in this list
    model: "vlp16"               # required. One of: vlp16, vlp16-hires, vlp32c, hdl32e, hdl64e-s2, hdl64e-s3,
                                 #   vls128, rs16, rs32, rs-helios, rs-helios-16p, rs-ruby, rs-bpearl,
                                 #   c16-v3, c16-v4, c32-v3, c32-v4, c32w
    bind_address: "0.0.0.0"      # IPv4 address the data socket binds to; default 0.0.0.0 (every interface)
    port: 2368                   # UDP data port, 0..65535; default 0 = the model's port (Velodyne 2368,
                                 #   RoboSense 6699, Leishen 2368)
    aux_port: 0                  # position/DIFOP port, 0..65535; default 0 = the model's port; 65535 = off
    multicast_group: ""          # IPv4 multicast group to join (224.0.0.0/4); default "" = none
    allowed_sources: []          # sender IPv4 addresses accepted, e.g. ["192.168.1.201"]; default [] = any
    receive_buffer_bytes: 8388608  # SO_RCVBUF request, bytes, 4096..1073741824; default 8388608 (8 MiB)
    calibration: ""              # calibration file path; default "" = built-in table or the sensor's DIFOP
    mount:                       # mounting pose in the vehicle frame; default null = estimated from the ground
      x: 0                       # m, forward, -100..100
      y: 0                       # m, left, -100..100
      z: 1.8                     # m, up, -100..100
      roll: 0                    # deg, about x, -180..180 (applied roll, then pitch, then yaw)
      pitch: 0                   # deg, about y, -180..180
      yaw: 0                     # deg, about z, -360..360
    return: strongest            # return used when the sensor sends two: strongest | last | first; default strongest
    time: host                   # packet time: host (receive clock) | sensor (sensor clock); default host
    rpm: 600                     # nominal spin rate, rev/min, 300..1200; default 600. Sizes the range image
    cut_angle: null              # deg, [0, 360): azimuth where one rotation ends; default null = azimuth wrap
    min_range_m: 0.3             # m, 0..50: returns closer than this are dropped (own vehicle); default 0.3

# Elevation map and output grid: rows along x (forward), columns along y (left).
grid:
  rows: 750                      # cells along x, 1..10000; default 750 (150 m at 0.2 m)
  cols: 500                      # cells along y, 1..10000; default 500 (100 m at 0.2 m)
  cell_m: 0.2                    # m, cell edge, (0, 5]; default 0.2
  vehicle_row: 250               # cell of the vehicle origin along x, 0..rows-1; default 250 (50 m behind)
  vehicle_col: 250               # cell of the vehicle origin along y, 0..cols-1; default 250 (centred)

# Thresholds of the double-projection method (defaults are the paper's values). All [live].
perception:
  obstacle_spread_m: 0.15        # m, > 0: max-min height in a cell above which it is an obstacle; default 0.15
  overhead_clearance_m: 2.5      # m, > 0: points higher above the cell's lowest point or the ground model are overhead
                                 # (bridges, branches): no obstacle; default 2.5
  ground_height_limit_m: 5.0     # m, > 0: H, Eq. 5 normalisation / ground search limit; default 5
  low_point_band_m: 0.05         # m, > 0: vh_th, Eq. 5, points this close to the cell minimum; default 0.05
  point_ground_m: 0.15           # m, > 0: Z_th, Eq. 4, |ground - z| below this is ground; default 0.15
  extremum_offset_near: 3        # cells, 1..100: Eq. 7 near cross-neighbourhood offset; default 3
  extremum_offset_far: 7         # cells, 1..100, >= extremum_offset_near: Eq. 7 far offset; default 7
  angle_smoothness: 0.75         # > 0: S_ath, Eq. 9 angle smoothness threshold; default 0.75
  distance_smoothness_factor: 1.75  # > 0: S_dth as a multiple of the flat-ground point spacing (paper: 1.5..2); default 1.75
  smoothness_neighbours: 10      # points, 1..1000: ground points each side in the same beam, Eq. 9; default 10
  min_road_component: 200        # pixels, 1..10000000: smaller range-image components are not road; default 200
  blind_radius_margin_m: 0.5     # m, >= 0: added to the computed blind circle radius; default 0.5
  obstacle_closing_m: 1.6        # m, > 0: d_th, obstacle clustering and closing distance; default 1.6
  fusion: bayes                  # bayes (Eq. 24-25) | vote2 | vote3 (voting, threshold 2 or 3); default bayes
  fusion_lambda: 1.2             # > 0: lambda, Eq. 24-25 weight of the road-and-reachable classifier; default 1.2
  posterior_min: 0.1             # (0, 1): lower clamp of the posteriors, Eq. 26-29; default 0.1
  posterior_max: 0.9             # (0, 1), > posterior_min: upper clamp; default 0.9
  posterior_window: 4            # scans, 1..64: Eq. 30 smoothing window; default 4
  estimate_mount: true           # estimate height, roll and pitch from the ground, warn on disagreement; default true
  vegetation_range_noise_m: 0.01 # m, >= 0: the sensor's range noise (1 sigma); grass roughness must exceed 3x its
                                 # height effect (E20); default 0.01
  vegetation_max_height_m: 0.2   # m, > 0: grass whose 1 m patch is at most this high is driven over (E20); default 0.2

# Threads and memory.
runtime:
  frames: 6                      # preallocated scan frames in the pool, 3..64; default 6
  threads:                       # one entry per stage thread; a thread not listed keeps its default
    - name: ingest               # ingest | perception | perception-lane | output
      core: 0                    # CPU to pin to, -1..1023; -1 = not pinned
      priority: 50               # SCHED_FIFO priority 1..99; 0 = normal scheduling
    - name: perception
      core: 1
      priority: 40
    - name: perception-lane      # road and reachable of one scan side by side (docs/runtime.md, "Lanes")
      core: 0
      priority: 40
    - name: output
      core: 1
      priority: 30
  lock_memory: true              # mlockall at start-up (one warning when not permitted); default true

# The drivable grid sent over UDP (docs/grid-protocol.md).
output:
  destination: "127.0.0.1"       # IPv4 unicast or multicast address, not 0.0.0.0; default 127.0.0.1
  port: 7400                     # UDP port, 1..65535; default 7400
  multicast_ttl: 1               # hops, 0..255, used when destination is multicast; default 1
  multicast_interface: ""        # IPv4 address of the outgoing interface; default "" = the kernel's choice
  height_layer: false            # add the ground-height layer to each frame; default false
  confidence_layer: false        # add the drivable-posterior layer to each frame; default false
  max_datagram_bytes: 1472       # UDP payload per datagram, bytes, 256..1472; default 1472

# Vehicle pose messages over UDP (docs/pose-protocol.md), used to carry the map between scans.
pose_input:
  bind_address: "0.0.0.0"        # IPv4 address to bind to; default 0.0.0.0
  port: 0                        # UDP port, 0..65535; default 0 = no pose input (vehicle assumed still)

logging:
  level: info                    # [live] trace | debug | info | warn | error | off; default info
  target: auto                   # auto (journal under systemd, else console) | console | journal; default auto
  status_interval_s: 5.0         # s, (0, 3600]: period of the counters log line and of systemd STATUS=; default 5
