"""Studies built on ripna_events.

They cover the paper's tables and figures, the guidance laws, the engines against each
other, their convergence, and the README's replay screenshot.

Each script runs as a module from the repository root, ``python -m analysis.NAME``
(``--help`` lists its options); what they share is in :mod:`analysis._report`. The
package ``ripna_events`` never imports this one.
"""
