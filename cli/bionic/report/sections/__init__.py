"""The report's sections, one module each, in the order the page shows them.

A new section is one module here (its `SECTION`: key, title, files read, shared inputs used,
`build(context) -> (Section, Facts)`, optionally front-page findings) and one line in SECTIONS;
`bionic.workflows.report` loops over SECTIONS and knows no section by name.
"""

from __future__ import annotations

from bionic.report.context import SectionSpec
from bionic.report.sections import (
    calibration,
    definitions,
    hertz,
    optimum,
    paper,
    plates,
    reconcile,
    response_surface,
    sliding,
    wear,
    wear_stages,
)

#: every section, in page order (also the order their front-page findings are listed in)
SECTIONS: tuple[SectionSpec, ...] = (
    paper.SECTION,
    calibration.SECTION,
    sliding.SECTION,
    response_surface.SECTION,
    optimum.SECTION,
    plates.SECTION,
    wear.SECTION,
    wear_stages.SECTION,
    hertz.SECTION,
    reconcile.SECTION,
    definitions.SECTION,
)
