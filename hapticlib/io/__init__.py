"""Files: device files, scenario files, logs (the one writer)."""
