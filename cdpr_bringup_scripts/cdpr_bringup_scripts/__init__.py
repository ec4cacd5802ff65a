"""Bring-up, experiment, recording, replay and bag analysis for the CDPR node set."""
