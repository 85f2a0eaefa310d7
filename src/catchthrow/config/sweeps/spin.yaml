# Paper §7 (ii): ball spin. The launch spin (world frame) bends the flight by
# the Magnus force; the predictor knows the drag (`perception.model_drag`)
# but not the spin, so what is left is the spin's own error. The ball flies
# along −x: +y spin is backspin (lift), −y topspin, +z sidespin.
name: spin
description: >-
  Launch spin (paper §7 (ii)) with drag and the Magnus force on, the predictor modelling the drag but
  not the spin: none, backspin, topspin and sidespin. Default scenario, uct, camera perception.
scenario_name: default
scenario_text: "flight: {drag: true, magnus: true}\nperception: {model_drag: true}"
trials: 50
seed: 300
cells:
  - {label: no_spin, overrides: "flight: {spin_radps: [0.0, 0.0, 0.0]}"}
  - {label: backspin_30radps, overrides: "flight: {spin_radps: [0.0, 30.0, 0.0]}"}
  - {label: backspin_60radps, overrides: "flight: {spin_radps: [0.0, 60.0, 0.0]}"}
  - {label: topspin_60radps, overrides: "flight: {spin_radps: [0.0, -60.0, 0.0]}"}
  - {label: sidespin_60radps, overrides: "flight: {spin_radps: [0.0, 0.0, 60.0]}"}
