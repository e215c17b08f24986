"""CLI: python -m reports OUT_FOLDER [--out REPORT_DIR]; prints the path of index.html.

Bad input (missing or corrupt files, empty results) prints one line
"reports: <file>: <problem>" to stderr and exits with status 2.
"""
import argparse
import sys

from . import ReportError, build


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports",
                                 description="Turn a compare output folder into an HTML report (index.html + PNGs).")
    ap.add_argument("folder", metavar="OUT_FOLDER", help="output folder of a compare run")
    ap.add_argument("--out", metavar="REPORT_DIR", help="report folder (default: OUT_FOLDER/report)")
    args = ap.parse_args(argv)
    try:
        path = build(args.folder, args.out, command=" ".join(["python -m reports"] + sys.argv[1:]))
    except ReportError as err:
        print(f"reports: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # writing the report folder (permissions, full disk)
        print(f"reports: {err.filename or args.out or args.folder}: cannot write: {err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reports: interrupted", file=sys.stderr)
        return 130
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
