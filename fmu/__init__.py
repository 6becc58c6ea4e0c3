"""The FlexArmHorizontal FMI 2.0 co-simulation FMU: variable table, engine, pythonfmu slave, build, reference files."""

__all__: list[str] = []
