"""Sonar ring geometry, dropout hold and the features the supervisor and controllers read."""
