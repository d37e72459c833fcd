"""Deployment sheets: what an installer carries to mount, orient and flash each beacon.

``beaconnav sheet`` builds one :class:`~beaconnav.sheet.model.Sheet` (the numbers: beacon
table, tape-measure distances, route coverage, totals, bill of materials) and renders it as a
self-contained HTML page, a printable PDF (WeasyPrint) and ``beacons.csv``.
"""
