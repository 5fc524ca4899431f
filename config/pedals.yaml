# The virtual foot-pedal block: one home for the pedal detector and the trainee emulator,
# both read it through isle_academy_ros.pedals.load_pedal_layout(path).
#
# Frame `console` (REP-103, metres):
#   origin  on the (calibrated) floor, in the middle of the pedal block's front edge,
#           i.e. the edge nearest the seated trainee;
#   x       forward: away from the trainee, towards the console (every pedal has x > 0);
#   y       to the trainee's left (left-foot pedals y > 0, right-foot energy pedals y < 0);
#   z       up; heights are heights of the foot sole above the calibrated floor.
#
# The foot is reduced to its "sole point": the point of the sole under the ball of the foot
# (where the trainee pushes a pedal), plus an axis-aligned contact patch around it
# (`sole_patch_m`) used only when that point is over no pedal (see `select rule` below).
#
# Per pedal:
#   foot         the foot that normally uses it (the emulator aims this foot); the detector
#                presses a pedal with whichever foot is on it, like a real pedal.
#   centre_m     [x, y] centre of the rectangular footprint (console frame, m).
#   size_m       [x, y] extent of the footprint along x (depth) and y (width), m.
#   top_height_m     the pedal's resting surface: a foot resting flat on it is at this height.
#   press_height_m   sole height below which the pedal counts as pressed.
#   release_height_m sole height above which a pressed pedal counts as released (hysteresis:
#                    press_height_m < release_height_m < top_height_m).
# Heights not given for a pedal come from `defaults`.
#
# Select rule (a foot presses one pedal at a time): the pedal whose footprint contains the
# sole point; else the pedal with the largest overlap with the sole patch; ties go to the
# nearest centre, then to the earlier pedal in this file. A pressed pedal stays pressed while
# the patch still overlaps it and the sole stays below its release height.
#
# Layout (seen from above, trainee at the bottom):
#
#        y>0 (left foot)                         y<0 (right foot, energy)
#   [arm_switch][cam_minus][cam_plus]  |  [coag_left] [bicoag_left]    back row,  x ~0.205
#   [ clutch   ][  camera          ]   |  [coag     ] [bicoag     ]    front row, x ~0.075
#   ---------------------------- front edge, x = 0 --------------------------------
#
# Energy pedals: the back row drives the left instrument (`*_left`), the front row the
# right instrument (`coag`, `bicoag`: the dVRK names); monopolar (`coag*`) on the inner
# side, bipolar (`bicoag*`) on the outer side.

frame: console

block:
  depth_m: 0.28     # along x, from the front edge (x = 0) to the back edge
  width_m: 0.64     # along y, centred on y = 0

sole_patch_m: [0.07, 0.08]   # [x, y] contact patch under the ball of the foot

defaults:
  top_height_m: 0.065
  press_height_m: 0.047      # ~2 cm of travel below the resting surface
  release_height_m: 0.055

pedals:
  clutch:
    foot: left
    centre_m: [0.075, 0.225]
    size_m: [0.10, 0.11]
  camera:
    foot: left
    centre_m: [0.075, 0.095]
    size_m: [0.10, 0.10]
  arm_switch:
    foot: left
    centre_m: [0.205, 0.225]
    size_m: [0.09, 0.11]
  cam_minus:
    foot: left
    centre_m: [0.205, 0.125]
    size_m: [0.09, 0.05]
  cam_plus:
    foot: left
    centre_m: [0.205, 0.065]
    size_m: [0.09, 0.05]
  coag_left:
    foot: right
    centre_m: [0.205, -0.095]
    size_m: [0.09, 0.10]
  bicoag_left:
    foot: right
    centre_m: [0.205, -0.225]
    size_m: [0.09, 0.10]
  coag:
    foot: right
    centre_m: [0.075, -0.095]
    size_m: [0.10, 0.10]
  bicoag:
    foot: right
    centre_m: [0.075, -0.225]
    size_m: [0.10, 0.10]
