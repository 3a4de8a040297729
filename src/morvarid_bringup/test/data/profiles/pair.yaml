# Two real nodes for the launcher's own tests: the simulated hull and the GNSS driver
# reading the hull's GNSS pty.
name: pair
description: launcher test - simulated hull and the GNSS driver on its pty
use_sim_time: true
nodes:
  sim_hull:
    package: morvarid_sim
    executable: sim_hull_node
    parameters: [morvarid_sim/config/sim_hull.yaml]
    set: {run_dir: $(run_dir), speedup: 2.0}
  gnss:
    package: morvarid_drivers
    executable: gnss_node
    parameters: [morvarid_drivers/config/gnss.yaml]
    set: {port: $(run_dir)/dev/gnss}
