robot:
  v_max: 0.3
  w_max: [1.0
