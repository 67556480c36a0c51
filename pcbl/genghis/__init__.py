"""The Genghis application: analysis of the hexapod's walking, on top of the API.

Gait states, CCN and Table 3.1 (:mod:`~pcbl.genghis.gait`); leg phases read from
traces (:mod:`~pcbl.genghis.phases`); the gait diagrams and speed plots of Figures
3.24-3.32 (:mod:`~pcbl.genghis.gaitplot`); named scenarios with their checks
(:mod:`~pcbl.genghis.scenarios`, ``pcbl run --scenario``); the gait-learning task of
section 6.4 on the simulator (:mod:`~pcbl.genghis.gait_task`).

May use: :mod:`pcbl.api` and everything below it, :mod:`sim2d`; never experiments
or the CLI.
"""
