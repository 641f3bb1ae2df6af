# expect: yaml-not-mapping
- cmd: TRAVERSE
  args: {distance_m: 1.0, mode: DRIVE}
