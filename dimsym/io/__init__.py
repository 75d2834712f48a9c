"""Files in and out: a mechanism file (YAML, JSON, TOML, URDF or MJCF) -> a validated `Mechanism`.

Takes untrusted text and gives plain data, then a `Mechanism` (bodies, joints, closures, the
named constants and their nominal values); bad input is an `InputError` naming the file, the
key or element and its line. Holds the bounded reader, the one expression reader, the URDF and
MJCF importers, and the atomic writing of outputs. Imports nothing else of dimsym but its errors.
"""
