robot: &r
  self: *r
