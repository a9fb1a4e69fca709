# Where does paper 000's claim "AFHTSMC settles faster than AFHSMC" hold?
#
# The paper prints neither the learning rate gamma_w of the switching gain w_hat nor
# the guard D_min (the guard is not in the paper at all). The ordering holds
# at gamma_w = 0.2 (the bundled scenarios; docs/models/cartpole.md §9.3); does it at other
# values? This sweep runs both controllers over gamma_w, log-spaced
# from 0.05 to 50, and D_min, on the bundled 100 s tracking scenarios:
#
#   fuzzy-sm sweep sweeps/paper000_gamma_w.yaml --jobs 2
name: paper000_gamma_w
description: AFHTSMC and AFHSMC over the unprinted gamma_w and the guard D_min.
scenarios:
  - ../scenarios/cartpole_afhtsmc.yaml
  - ../scenarios/cartpole_afhsmc.yaml
vary:
  controller.learning_rates.w: {logspace: [0.05, 50, 7]}
  controller.bounds.d_min: {values: [0.1, 0.2, 0.3]}
metrics: [controller.transition_time, controller.late_max_abs_S, outputs.x1.late_max_error]
chunk: 11
