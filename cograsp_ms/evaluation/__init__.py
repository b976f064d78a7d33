"""Task evaluation in full physics: policies' pairs planned and executed, episodes, reports."""
