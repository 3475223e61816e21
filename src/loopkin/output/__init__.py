"""Output stages: files (CSV/JSON), plots and the meshcat replay. Import the submodule you need; nothing heavy here."""
