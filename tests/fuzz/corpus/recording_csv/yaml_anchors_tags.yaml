%YAML:1.0
---
size: &wh [64, 48]
resolution: *wh
camera_model: !!str "pinhole"
intrinsics:
  - 50
  - !!float 50
  - 32
  - 24
T_BS: !!opencv-matrix
  rows: 4
  cols: 4
  data: [[1, 0, 0, 0], [0, 1, 0, 0],
         [0, 0, 1, 0], [0, 0, 0, 1]]
rate_hz: 20
rate_hz: 30
? [complex, key]
: {flow: map, with: [nested, "quoted, text"]}
loop: &l [*l]
microsnap_origin_ns: 1000000000
microsnap_start_wxyz: [1, 0, 0, 0]
...
