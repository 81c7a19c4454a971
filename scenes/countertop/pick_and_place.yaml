# The counter-top scene (scene.yaml) with a can to pick and place (scripts/pick_and_place.py):
# the Panda stands at a kitchen counter, a wall cabinet hangs above the back of the counter,
# and a cereal box, a kettle, a jar, a toaster and the can stand on it. The can stands 5 mm
# above the counter (whose top is at z = -0.005): contact with a supporting surface is not
# modelled, so an object resting on one would be in collision the moment it is lifted. Box dimensions are full side lengths, cylinder
# dimensions [height, radius], orientations quaternions (x, y, z, w). Metres, robot base
# at the world origin.
name: countertop_pick_and_place
world:
  collision_objects:
    - id: counter
      primitives:
        - type: box
          dimensions: [0.80, 1.60, 0.10]
      primitive_poses:
        - position: [0.55, 0.0, -0.055]
          orientation: [0, 0, 0, 1]
    - id: back_wall
      primitives:
        - type: box
          dimensions: [0.10, 1.60, 1.30]
      primitive_poses:
        - position: [1.00, 0.0, 0.60]
          orientation: [0, 0, 0, 1]
    - id: wall_cabinet
      primitives:
        - type: box
          dimensions: [0.32, 1.20, 0.50]
      primitive_poses:
        - position: [0.79, 0.0, 0.80]
          orientation: [0, 0, 0, 1]
    - id: cereal_box
      primitives:
        - type: box
          dimensions: [0.08, 0.20, 0.30]
      primitive_poses:
        - position: [0.52, 0.0, 0.15]
          orientation: [0, 0, 0.0871557, 0.9961947]
    - id: kettle
      primitives:
        - type: cylinder
          dimensions: [0.24, 0.08]
      primitive_poses:
        - position: [0.45, -0.38, 0.12]
          orientation: [0, 0, 0, 1]
    - id: jar
      primitives:
        - type: cylinder
          dimensions: [0.16, 0.05]
      primitive_poses:
        - position: [0.42, 0.36, 0.08]
          orientation: [0, 0, 0, 1]
    - id: toaster
      primitives:
        - type: box
          dimensions: [0.16, 0.28, 0.18]
      primitive_poses:
        - position: [0.75, -0.05, 0.09]
          orientation: [0, 0, 0, 1]
    - id: can
      primitives:
        - type: cylinder
          dimensions: [0.12, 0.03]
      primitive_poses:
        - position: [0.30, 0.32, 0.06]
          orientation: [0, 0, 0, 1]
