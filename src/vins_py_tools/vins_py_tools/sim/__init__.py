"""Synthetic EuRoC-like stereo-inertial sequences (`vins-tools simulate`).

trajectory.py  ground-truth loading/validation, continuous-time spline T_w_b(t)
builtins.py    built-in trajectories (hover_then_fly, hover, pure_rotation, fast, static)
presets.py     --preset ideal | realistic: every effect's option and its two values
imu.py         synthetic IMU (noise, bias random walk; realistic: bias instability, scale, misalignment, vibration)
scene.py       procedural textured room with boxes and pillars
scene_euroc.py EuRoC-like room (--scene euroc): blank walls, mats, tape, posters, windows, clutter
euroc_textures.py  texture mosaics cut from the real EuRoC frames of the shared data (read at run time)
photometry.py  auto-exposure, vignetting, dark stretches (realistic preset)
calibration.py rendered cameras that differ from the config's calibration (realistic preset)
render.py      camera model (radtan) and the stereo ray-caster
writer.py      ASL folder files (csv, sensor.yaml, PNG)
pipeline.py    simulate(): all of the above, temporary folder, bag, manifest
commands.py    the CLI
"""
