"""Quiet Warp's start-up banner and per-module load lines for command-line tools and apps."""

import warp as wp


def quiet_warp() -> None:
    """Only warnings and errors from Warp (call before the first ``wp.init``)."""
    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING
