"""The top of the testbed: vehicles, station, links, run loop, recording, CLI.

This is the only package that imports :mod:`pymavlink` and :mod:`rerun`.
"""
