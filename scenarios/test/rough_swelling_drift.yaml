# a 4.5 m drift swelling to 7.5 m and back, with 0.22 m rough walls
# written by scenarios/make_scenarios.py
name: rough_swelling_drift
walls:
- - [-8.0, -2.25]
  - [20.0, -2.25]
  - [30.0, -3.75]
  - [45.0, -3.75]
  - [55.0, -2.25]
  - [78.0, -2.25]
  - [78.0, 2.25]
  - [55.0, 2.25]
  - [45.0, 3.75]
  - [30.0, 3.75]
  - [20.0, 2.25]
  - [-8.0, 2.25]
  - [-8.0, -2.25]
route:
- [0.0, 0.0]
- [70.0, 0.0]
roughness: {sigma: 0.22, correlation_length: 2.0, seed: 11}
width: 4.5
