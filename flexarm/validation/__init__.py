"""Accuracy studies: the commands that compute the figures the docs quote, against the exudyn witness or exact
responses (speed is measured in ``benchmarks/``, accuracy here). Each module runs as
``python -m flexarm.validation.<name>`` and prints its table (some also write a figure into ``out/``):

- ``arm3d_fe``: the 3-D arm's linear model (what FlexArm3D runs) against the exudyn 3-D witness: in-plane
  pulses, slews, the inter-plane Coriolis case, the gravity sag and the joint pulses about it;
- ``combined_slew``: joint 1 slewing while theta3 moves, the FMU against the exudyn witness;
- ``gravity_fe``: the gravity figures (the vertical modes and statics about the sag, FlexArm3D's sag, the pulses
  at g/10 and g) against the exudyn arm;
- ``horizontal_gravity``: the horizontal frequency shifts under gravity over the theta3 grid against the FE;
- ``vertical_gravity``: the in-plane modes with the weights' preload and about the sag;
- ``slew_accuracy``: the FMU's joint-1 slew from a theta1 table against the exact response to the cycloid.

The modules import exudyn, fmpy and pythonfmu as they need them; importing this package imports none of them.
"""

__all__: list = []  # the studies are the submodules named above
