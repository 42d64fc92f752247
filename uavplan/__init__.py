"""uavplan: GBSO-CR UAV path planning, JSBSim flyability checks and MAVLink mission export.

This package is the top floor: the command line, which drives the packages below it
(``planner`` < ``aircraft`` < ``validator`` < ``service``). Nothing below imports it.
"""

__version__ = "0.2.0"
