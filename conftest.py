# Workspace-wide pytest set-up: the process-level fixtures (ros_domain, launch,
# node_processes) live in morvarid_bringup.testing.
pytest_plugins = ["morvarid_bringup.testing"]
