# The environment's own equations (thesis §4.2.1): isolates the agent from model error.
type: GroundTruth
