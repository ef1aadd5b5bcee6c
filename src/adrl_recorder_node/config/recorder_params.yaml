# Parameters of the recorder node (ros2 param file format).
adrl_recorder:
  ros__parameters:
    # The MCAP file to write.
    output: "run.mcap"
    # The run's resolved configuration as JSON (recorded as metadata and on /adrl/run_config).
    run_config: "{}"
    seed: 0
    # Seconds between chunk flushes: at most about this much is lost on SIGKILL.
    flush_period: 0.5
