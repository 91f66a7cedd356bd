"""The ground floor: what every other package shares and nothing else — strict configuration models and
TOML loading, the rate table, vehicle geometry and limits, geodesy, MCAP writing and reading, real-time
thread helpers. It imports no other package of the project (checked by the import contracts in
pyproject.toml)."""
