"""Simulated launches and campaigns, the legacy stand, datasets, the bench file and the CLI ``avubench``."""
