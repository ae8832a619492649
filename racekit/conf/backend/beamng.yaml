# BeamNG.tech soft-body cars through beamngpy (racekit[beamng]); the thesis's own simulator. See docs/beamng.md.
# Connects to BeamNG.tech at host:port, or launches it from `home` (or BNG_HOME) when nothing listens there.
type: beamng
host: localhost
port: 25252
home: null              # null: BNG_HOME; neither: connect only
user: null
launch: true
headless: false
timeout_s: 30.0         # any one call (step, poll, teleport); never a hang
launch_timeout_s: 300.0 # launching, loading the level and the scenario
steps_per_second: 100   # deterministic mode; an action period must be a whole number of steps
level: smallgrid        # BeamNG's empty flat plane
road: auto              # auto: DecalRoad on a flat track, MeshRoad with elevation; level: the level's own road
material: track_editor_C_center
mesh_material: track_editor_A_center
road_depth_m: 2.0
origin: [0.0, 0.0, 0.0] # the track frame's origin in the level
shift_mode: realistic_automatic  # the thesis's gearbox
start_gear: 2           # the thesis: gear 2 at every reset
safe_spawn: true
spawn_lift_m: 0.5
settle_steps: 30
