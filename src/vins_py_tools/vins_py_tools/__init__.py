"""VINS-Stereo offline tools: datasets, simulator, evaluation, timing, diagnostics and reports.

Importable without ROS: bags are read and written with `rosbags`.
"""
__version__ = "0.1.0"
