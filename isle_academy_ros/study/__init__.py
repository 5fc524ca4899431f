"""Studies of virtual trainees: headless lockstep sessions of the whole graph's cores, and cohorts of them."""
