"""Pure physics: functions of floats or CasADi symbols; nothing here knows the solver."""
