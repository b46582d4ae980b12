"""The application layer: YAML configs, the stage runner, reports and the command line."""
