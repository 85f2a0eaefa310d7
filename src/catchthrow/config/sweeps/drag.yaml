# Paper §7 (ii): aerodynamic drag, a systematic error of a drag-free
# ballistic estimate. Three cells on the same seeds: no drag (the paper's
# flight); drag on the ball with the predictor flying its estimate by
# eq. (11) (unaware); and with the predictor fitting and flying under drag
# (`perception.model_drag`). The throw is aimed by eq. (11) in every cell.
name: drag
description: >-
  Aerodynamic drag (paper §7 (ii)): drag off; drag on with the predictor unaware of it; drag on with
  the predictor modelling it. Default scenario, uct, camera perception.
scenario_name: default
trials: 50
seed: 300
cells:
  - {label: drag_off, overrides: "flight: {drag: false}\nperception: {model_drag: false}"}
  - {label: drag_on_predictor_unaware, overrides: "flight: {drag: true}\nperception: {model_drag: false}"}
  - {label: drag_on_predictor_aware, overrides: "flight: {drag: true}\nperception: {model_drag: true}"}
