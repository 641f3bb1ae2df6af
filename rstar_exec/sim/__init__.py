"""Plants (the robot or its models) and the scenarios they share."""
