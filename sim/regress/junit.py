"""JUnit XML for CI systems (GitLab, Jenkins, GitHub test reporters).

One <testsuite> per suite case (its time = the summed run time of its seeds), one <testcase>
per metric named after it with classname `regress.<case>`; a regression is a <failure> with
the one-line message; a metric undefined in the baseline is <skipped>.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

from sim.io.files import atomic_file
from sim.regress.baseline import Check
from sim.regress.suite import SuiteResult


def junit_tree(checks: list[Check], result: SuiteResult, *, suite_name: str,
               baseline_path: str, baseline_tracker: str) -> ET.ElementTree:
    root = ET.Element("testsuites", name=suite_name, tests=str(len(checks)),
                      failures=str(sum(c.failed for c in checks)), errors="0",
                      time=f"{result.wall:.3f}")
    by_case: dict[str, list[Check]] = {}
    for c in checks:
        by_case.setdefault(c.case, []).append(c)
    for case, cs in by_case.items():
        ts = ET.SubElement(root, "testsuite", name=f"regress.{case}", tests=str(len(cs)),
                           failures=str(sum(c.failed for c in cs)), errors="0",
                           skipped=str(sum(c.verdict == "n/a" for c in cs)),
                           time=f"{result.seconds.get(case, 0.0):.3f}")
        props = ET.SubElement(ts, "properties")
        for k, v in (("tracker", result.tracker), ("baseline", baseline_path),
                     ("baseline_tracker", baseline_tracker)):
            ET.SubElement(props, "property", name=k, value=str(v))
        for c in cs:
            tc = ET.SubElement(ts, "testcase", classname=f"regress.{case}", name=c.metric,
                               time="0")
            if c.failed:
                f = ET.SubElement(tc, "failure", type="regression", message=c.message())
                f.text = c.message()
            elif c.verdict == "n/a":
                ET.SubElement(tc, "skipped", message=f"{c.metric} is undefined in the baseline")
            else:
                out = ET.SubElement(tc, "system-out")
                out.text = f"{c.verdict}: {c.message()}"
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(path, tree: ET.ElementTree) -> None:
    with atomic_file(path) as fh:
        tree.write(fh, encoding="utf-8", xml_declaration=True)
