boxes: &s {b1: *s}
