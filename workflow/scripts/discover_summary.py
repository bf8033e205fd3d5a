"""Snakemake script: the verdicts of every data set in one table, scored against the
synthetic data sets' truth files (dcmdt.discovery_bench.summary), and its page."""
import os
from pathlib import Path

from dcmdt.discovery_bench import summary, write_table_page
from dcmdt.jsonio import write_json

sm = snakemake  # noqa: F821
table = summary([Path(p) for p in sm.input])
write_json(Path(sm.output[0]), table)
page = Path(sm.output[1])
if table["scored"] is not None:
    links = {Path(v).parent.relative_to(page.parent).as_posix(): os.path.relpath(
        Path(v).parent / "discovery.html", page.parent) for v in sm.input}
    write_table_page(page, table["scored"], f"Discovery on the synthetic data ({sm.params.profile})",
                     "<p>Every data set of data_synthetic/ discovered by its own <code>dcmdt "
                     "discover</code> (results/…/discovery/&lt;set&gt;/verdict.json and "
                     "discovery.html, linked; the runs of a group shared); each verdict scored "
                     "against the truth file beside the data set, read only here.</p>",
                     links)
else:
    page.write_text("<html><body><p>No data set with a truth file: nothing to score.</p>"
                    "</body></html>")
Path(sm.log[0]).write_text("\n".join(f"{r['data_set']}: {r['effect']} {r['parameters']}"
                                     for r in table["verdicts"]) + "\n")
