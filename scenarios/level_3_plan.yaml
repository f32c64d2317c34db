# a DXF mine plan (millimetres): a 60 deg bend and a crosscut passed straight
# written by scenarios/make_sample_plan.py
name: level_3_plan
plan:
  file: level_3_plan.dxf
  walls_layer: DRIVES
  route_layer: CENTRELINE
junctions:
- s: 20.0
  command: straight
width: 5.0
