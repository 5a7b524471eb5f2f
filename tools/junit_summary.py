#!/usr/bin/env python3
"""Sum every JUnit XML under a directory into the closing line 'N passed, N failed, N skipped'.

Exit 1 if anything failed or was skipped (no test is skipped silently), or if no test ran."""

import pathlib
import sys
import xml.etree.ElementTree as ET


def main(root):
    passed = failed = skipped = 0
    problems = []
    for path in sorted(pathlib.Path(root).rglob("*.xml")):
        try:
            tree = ET.parse(path)
        except ET.ParseError as exc:
            problems.append(f"{path}: unreadable JUnit XML ({exc})")
            failed += 1
            continue
        for case in tree.iter("testcase"):
            name = f"{case.get('classname', '')}.{case.get('name', '')}"
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                problems.append(f"FAILED {name} ({path.name})")
            elif case.find("skipped") is not None:
                skipped += 1
                problems.append(f"SKIPPED {name} ({path.name})")
            else:
                passed += 1
    for line in problems:
        print(line)
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 0 if failed == 0 and skipped == 0 and passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "."))
