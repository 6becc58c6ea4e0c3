site_name: flexarm
site_description: Exact system modes of a 3-D two-link flexible arm, its FMUs and its FE witness
docs_dir: docs
site_dir: out/site
# the built-in theme: no web fonts, no network at build or view time
theme:
  name: mkdocs
  highlightjs: false
# links to files outside docs/ (the sub-READMEs, the repository's README) are checked by tests/test_readme.py
validation:
  links:
    not_found: info
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            members_order: source
nav:
  - index.md
  - guide.md
  - model.md
  - numerics.md
  - planes-and-gravity.md
  - fmus.md
  - verification.md
  - performance.md
  - extending.md
  - API:
      - api/index.md
      - modal:
          - api/modal.md
          - api/modal.arm3d.md
          - api/modal.basis.md
          - api/modal.batch.md
          - api/modal.calibrate.md
          - api/modal.frequency.md
          - api/modal.geometry.md
          - api/modal.gravity.md
          - api/modal.gravity_statics.md
          - api/modal.interplane.md
          - api/modal.joints.md
          - api/modal.linear.md
          - api/modal.loads.md
          - api/modal.maps.md
          - api/modal.modes.md
          - api/modal.parameters.md
          - api/modal.preloaded.md
          - api/modal.response.md
          - api/modal.solvers.md
          - api/modal.tables.md
          - api/modal.vertical.md
          - api/modal.vertical_loads.md
          - api/modal.vertical_sag.md
      - fe_reference:
          - api/fe_reference.md
          - api/fe_reference.arm3d.md
          - api/fe_reference.cli.md
          - api/fe_reference.compare.md
          - api/fe_reference.gravity.md
          - api/fe_reference.harmonic.md
          - api/fe_reference.model.md
          - api/fe_reference.modes.md
          - api/fe_reference.slew.md
          - api/fe_reference.transient.md
          - api/fe_reference.vertical.md
      - fmu:
          - api/fmu.md
          - api/fmu.build.md
          - api/fmu.cli.md
          - api/fmu.demo3d.md
          - api/fmu.driver.md
          - api/fmu.engine.md
          - api/fmu.engine3d.md
          - api/fmu.guard.md
          - api/fmu.native.md
          - api/fmu.native.build.md
          - api/fmu.native.testing.md
          - api/fmu.reference.md
          - api/fmu.slave.md
          - api/fmu.slave3d.md
          - api/fmu.variables.md
          - api/fmu.variables3d.md
      - flexarm:
          - api/flexarm.md
          - api/flexarm.cli.md
          - api/flexarm.design_cli.md
          - api/flexarm.figures.md
          - api/flexarm.studies.md
          - api/flexarm.validation.md
          - api/flexarm.validation.arm3d_fe.md
          - api/flexarm.validation.combined_slew.md
          - api/flexarm.validation.gravity_fe.md
          - api/flexarm.validation.horizontal_gravity.md
          - api/flexarm.validation.slew_accuracy.md
          - api/flexarm.validation.vertical_gravity.md
