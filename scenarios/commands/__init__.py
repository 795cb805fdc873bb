"""One module per `ppbr-sim` sub-command; each exposes `register(subparsers)`.

A command's module imports heavy dependencies (mujoco, rerun) inside its handler, so that
`ppbr-sim --help` and the purely symbolic commands start fast.
"""
