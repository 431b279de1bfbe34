"""Data folder of the pretrained checkpoints (``<model>-<shape>/``); see :mod:`pushmodels.pretrained`."""
