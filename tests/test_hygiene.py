"""The repository holds no absolute paths of a machine and nothing that looks like a secret
(paths inside the container, /home/app, are the image's own)."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATH = re.compile(r"(?<![\w.])(/work/|/root/|/tmp/|/Users/|/home/(?!app\b)\w+|[A-Z]:\\\\Users)")
SECRET = re.compile(r"BEGIN [A-Z ]*PRIVATE KEY|AKIA[0-9A-Z]{16}|gh[pousr]_[A-Za-z0-9]{30,}|"
                    r"(?i:(password|passwd|secret|api_key|token)\s*[:=]\s*['\"][^'\"\s]{8,}['\"])")


def tracked_text_files():
    names = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    for name in names:
        p = ROOT / name
        if p.suffix in (".npz", ".png", ".gif") or not p.is_file() or name == "tests/test_hygiene.py":
            continue
        try:
            yield name, p.read_text()
        except UnicodeDecodeError:
            continue


def test_scanner_finds_what_it_looks_for():
    assert PATH.search("cache in /root/.cache") and PATH.search("at /home/alice/x")
    assert not PATH.search("WORKDIR /home/app/beam-flutter") and not PATH.search("a/tmp/b")
    assert SECRET.search('token = "abcdefghijkl"') and not SECRET.search("token = request.get(k)")


def test_no_absolute_paths_or_secrets_in_the_repository():
    found = [(name, m.group(0)) for name, text in tracked_text_files()
             for pat in (PATH, SECRET) for m in [pat.search(text)] if m]
    assert found == []
