"""Plans as training data: representations, dataset generation, storage and loading."""
