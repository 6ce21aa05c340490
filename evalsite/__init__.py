"""The evaluation site: crowd-sourced perceptual studies of talking-head videos."""
