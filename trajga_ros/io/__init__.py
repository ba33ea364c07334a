"""Input and output: field validation, the scenario file, result serialisation, data files."""
