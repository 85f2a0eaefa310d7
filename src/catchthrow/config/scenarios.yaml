# Named scenarios. Each overrides the dataclass defaults of catchthrow.config
# (which are the `default` scenario). World frame: robot base at the origin,
# launcher on the +x axis firing back towards the robot. See README "Geometry".

# Base on the floor; target on the floor 2.5 m from the launcher's muzzle, on
# the muzzle–robot line: 1.3 m in front of the base (the paper's §5 reading).
default:
  name: default

# Base on the floor; target 2.5 m from the BASE (the other reading of the
# paper's "target distance of 2.5 m"). Beyond the iiwa's rated joint speed.
paper_floor:
  name: paper_floor
  target:
    reference: base
    distance_m: 2.5

# The base raised on a pedestal until a target 2.5 m from the base becomes
# reachable within rated joint speed: the hard case.
pedestal_2p5:
  name: pedestal_2p5
  robot:
    base_height_m: 1.2
  launcher:
    muzzle_height_m: 2.2
  target:
    reference: base
    distance_m: 2.5
