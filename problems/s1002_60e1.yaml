# S1002 wheel on new 60E1 rail, 1:40 cant, standard gauge: a European reference design problem.
# The new pair has a high equivalent conicity (0.177 at 3 mm) and a contact jump at the centre;
# the design asks for conicity 0.08 over |y_w| <= 3 mm, then a C2 rise to ΔR* = 1.5 mm at ±6 mm,
# with a "follow" band (the wheel moving away from its rail keeps its contact near the crown).
# The splice follows the wheel envelope beyond the band with automatic clearance ramps, so the
# S1002 throat stays clear of the gauge corner (with the former fixed 2-12 mm transitions it
# touched it from |y_w| = 3.7 mm).
# Under load this design is not yet right: the loaded ΔR (Kik-Piotrowski) leaves ΔR* by 1.8 % at
# 10 kN and 3.6 % at 70 kN, and 36 of the 121 positions have conformal patches (the followed
# contact's patch spreads over the rail traced by the other branch); the loaded goals of the
# flagship are therefore not set here (rpo design reports the loaded figures all the same).
schema_version: 1
name: s1002_60e1
description: S1002 on 60E1 1:40, gauge 1435 (14 mm), flange-back 1360, r0 460 mm
wheel: S1002
rail: 60E1
track:
  gauge: 1435.0
  gauge_depth: 14.0
  cant: "1:40"
wheelset:
  flange_back: 1360.0
  taping_offset: 70.0
  radius: 460.0
sweep: {y_min: -12.0, y_max: 12.0, step: 0.1}
target:
  rrd:
    kind: parametric
    conicity: 0.08
    onset: 3.0
    delta_r_end: 1.5
  band:
    kind: follow
    centre: 2.0
    rate: 0.3
design:
  y_end: 6.0
  margin: 0.25
  mode: both
grinding:
  removal_only: true
  max_removal: 2.0
  max_gauge_widening: 1.0
verify:
  load: 70000.0
goals:
  rrd_error_pct: 1.0
  conicity_3mm: [0.05, 0.10]
  max_jump_mm: 1.0
