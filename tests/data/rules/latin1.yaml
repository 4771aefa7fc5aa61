robot:
  v_max: ÿ
