"""Survey planner, search-ball and LOS guidance laws and the differential-thrust mixer."""
