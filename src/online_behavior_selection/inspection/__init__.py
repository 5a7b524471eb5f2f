"""Looking at the system: belief bars for rviz (pure layout + a thin node)."""
