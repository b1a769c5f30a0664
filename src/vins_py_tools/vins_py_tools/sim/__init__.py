"""Synthetic EuRoC-like stereo-inertial sequences (`vins-tools simulate`).

trajectory.py  ground-truth loading/validation, continuous-time spline T_w_b(t)
builtins.py    built-in trajectories (hover_then_fly, pure_rotation, fast)
imu.py         synthetic IMU (noise, bias random walk) and the recorded-IMU option
scene.py       procedural textured room with boxes and pillars
render.py      camera model (radtan) and the stereo ray-caster
writer.py      ASL folder files (csv, sensor.yaml, PNG)
pipeline.py    simulate(): all of the above, temporary folder, bag, manifest
commands.py    the CLI
"""
