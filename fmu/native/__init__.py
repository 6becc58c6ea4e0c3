"""The native FMU FlexArmHorizontalNative: the modal model and FMI 2.0 interface in C, built from Python's tables."""

from .build import FMU_FILENAME, MODEL_NAME, build_native_fmu

__all__ = ["build_native_fmu", "FMU_FILENAME", "MODEL_NAME"]
