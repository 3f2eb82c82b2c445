"""The studies: launches, campaign, budget, legacy stand, comparison, datasets, analysis, demo."""
