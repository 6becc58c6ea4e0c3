"""``python -m fmu.native [-o DIR]``: build FlexArmHorizontalNative.fmu and validate it."""

from .build import main

raise SystemExit(main())
