#!/usr/bin/env bash
# Points the code's citations of the design specs at the copies in the repository (issue 14 item 8):
#   in code comments     fpfs.md §10            -> docs/design/fpfs.md §10
#                        ../shared/design/X.md  -> docs/design/X.md
#   in Markdown          lensing.md §7.4        -> design/lensing.md §7.4 (relative to the file:
#                        ../shared/design/X.md     ../design/X.md from docs/sub/, ../../../docs/design/X.md
#                                                  from tests/data/reference/, ...)
# for X in fpfs, lensing, service, simulation. Only comments are touched in code (C++ and proto //
# and /* */ comments, Python comments and docstrings, # comments of shell, CMake and YAML), never
# string literals, so help texts and messages stay as they are. docs/design/ itself (whose bare
# names are its own siblings) and the data files under tests/data/ are left alone (their READMEs
# are Markdown and are rewritten). Idempotent: a name already preceded by a path is not matched
# again. Citations of a section that docs/design/X.md has no heading for
# are reported on stderr.
#   scripts/dev/cite-design-docs.sh            rewrite the tracked files in place, list what changed
#   scripts/dev/cite-design-docs.sh --check    change nothing; exit 1 if something would change or
#                                              a cited section is missing
set -euo pipefail
cd "$(dirname "$0")/../.."
mode=apply
case "${1:-}" in
  "") ;;
  --check) mode=check ;;
  *) echo "usage: $0 [--check]" >&2; exit 2 ;;
esac
script=$(cat <<'PY'
import io, os, re, sys, tokenize

MODE = sys.argv[1]
NAMES = r"(?:fpfs|lensing|service|simulation)"
SELF = "scripts/dev/cite-design-docs.sh"
# A bare name: not part of a longer name or path (so "docs/design/fpfs.md", "fpfs-anacal-notes.md"
# and "xfpfs.md" never match).
BARE = re.compile(r"(?<![A-Za-z0-9_./-])(" + NAMES + r")\.md(?![A-Za-z0-9_])")
OUTSIDE = re.compile(r"(?:/work/|(?:\.\./)+)shared/design/(" + NAMES + r")\.md(?![A-Za-z0-9_])")


def rewrite_comment(text):
    text = OUTSIDE.sub(r"docs/design/\1.md", text)
    return BARE.sub(r"docs/design/\1.md", text)


def apply_spans(source, spans):
    out, last = [], 0
    for start, end in spans:
        out.append(source[last:start])
        out.append(rewrite_comment(source[start:end]))
        last = end
    out.append(source[last:])
    return "".join(out)


def c_comment_spans(s):
    """Comment spans of C, C++ and proto text; strings, raw strings and char literals skipped."""
    spans, i, n = [], 0, len(s)
    while i < n:
        c = s[i]
        if s.startswith("//", i):
            j = s.find("\n", i)
            j = n if j < 0 else j
            spans.append((i, j))
            i = j
        elif s.startswith("/*", i):
            j = s.find("*/", i + 2)
            j = n if j < 0 else j + 2
            spans.append((i, j))
            i = j
        elif c == '"':
            m = re.search(r"(?:^|(?<=[^A-Za-z0-9_]))(?:u8|u|U|L)?R$", s[max(0, i - 3):i])
            if m:  # raw string R"delim( ... )delim"
                k = s.find("(", i)
                delim = s[i + 1:k]
                j = s.find(")" + delim + '"', k)
                i = n if j < 0 else j + len(delim) + 2
                continue
            i += 1
            while i < n and s[i] != '"' and s[i] != "\n":
                i += 2 if s[i] == "\\" else 1
            i += 1
        elif c == "'":
            prev = re.search(r"[A-Za-z0-9_]+$", s[max(0, i - 8):i])
            if prev and prev.group(0) not in ("u8", "u", "U", "L"):
                i += 1  # a digit separator (100'000'000)
                continue
            i += 1
            while i < n and s[i] != "'" and s[i] != "\n":
                i += 2 if s[i] == "\\" else 1
            i += 1
        else:
            i += 1
    return spans


def hash_comment_spans(s, shell):
    """# comments of shell, CMake and YAML text, outside quotes."""
    spans, offset = [], 0
    for line in s.splitlines(keepends=True):
        quote, i = None, 0
        while i < len(line):
            c = line[i]
            if quote:
                if c == "\\" and quote == '"':
                    i += 1
                elif c == quote:
                    quote = None
            elif c in "'\"":
                quote = c
            elif c == "#" and (not shell or i == 0 or line[i - 1] in " \t;"):
                spans.append((offset + i, offset + len(line.rstrip("\n"))))
                break
            i += 1
        offset += len(line)
    return spans


def python_comment_spans(s):
    """Comments and docstrings (a string that is a statement of its own) of Python text."""
    lines = io.StringIO(s).readlines()  # split as tokenize does (on \n only)
    starts = [0]
    for line in lines:
        starts.append(starts[-1] + len(line))
    pos = lambda rc: starts[rc[0] - 1] + rc[1]
    spans, toks = [], list(tokenize.generate_tokens(io.StringIO(s).readline))
    for k, t in enumerate(toks):
        if t.type == tokenize.COMMENT:
            spans.append((pos(t.start), pos(t.end)))
        elif t.type == tokenize.STRING:
            before = toks[k - 1].type if k else tokenize.NEWLINE
            after = toks[k + 1].type if k + 1 < len(toks) else tokenize.NEWLINE
            if before in (tokenize.NEWLINE, tokenize.NL, tokenize.INDENT, tokenize.DEDENT,
                          tokenize.ENCODING) and after in (tokenize.NEWLINE, tokenize.ENDMARKER):
                spans.append((pos(t.start), pos(t.end)))
    return spans


def rewrite_markdown(path, s):
    design = os.path.relpath("docs/design", os.path.dirname(path) or ".")
    s = OUTSIDE.sub(lambda m: design + "/" + m.group(1) + ".md", s)
    return BARE.sub(lambda m: design + "/" + m.group(1) + ".md", s)


C_LIKE = (".h", ".hh", ".hpp", ".c", ".cc", ".cpp", ".cxx", ".proto")
HASH = (".cmake", ".yaml", ".yml", ".txt", ".toml", ".cfg", ".service")
paths = [p for p in sys.stdin.buffer.read().decode().split("\0") if p]
changed = []
for path in paths:
    if path == SELF or path.startswith("docs/design/") or not os.path.isfile(path):
        continue
    if path.startswith("tests/data/") and not path.endswith(".md"):
        continue
    name = os.path.basename(path)
    try:
        with open(path, encoding="utf-8") as f:
            s = f.read()
    except UnicodeDecodeError:
        continue  # binary or not UTF-8: no citations to fix
    if "shared/design/" not in s and not BARE.search(s):
        continue
    if path.endswith(".md"):
        new = rewrite_markdown(path, s)
    elif path.endswith(C_LIKE):
        new = apply_spans(s, c_comment_spans(s))
    elif path.endswith(".py"):
        try:
            new = apply_spans(s, python_comment_spans(s))
        except (tokenize.TokenError, SyntaxError) as e:
            print(f"cite-design-docs: {path}: not tokenizable ({e}); left alone", file=sys.stderr)
            continue
    elif path.endswith((".sh", ".bash")) or s.startswith("#!"):
        new = apply_spans(s, hash_comment_spans(s, shell=True))
    elif name == "CMakeLists.txt" or name.startswith("Dockerfile") or path.endswith(HASH):
        new = apply_spans(s, hash_comment_spans(s, shell=False))
    else:
        continue
    if new != s:
        changed.append(path)
        if MODE == "apply":
            with open(path, "w", encoding="utf-8") as f:
                f.write(new)

for path in changed:
    print(path)
verb = "would change" if MODE == "check" else "changed"
print(f"cite-design-docs: {verb} {len(changed)} file(s)", file=sys.stderr)

# Every cited section must exist: a "## N." / "### N.M" heading (or a range "## N–M.") in the doc.
HEADING = re.compile(r"^#{2,4} ([0-9]+(?:\.[0-9]+)*)(?:[–-]([0-9]+(?:\.[0-9]+)*))?\.? ", re.M)
CITED = re.compile(r"(?:docs/)?design/(" + NAMES + r")\.md((?: ?,? ?§[0-9]+(?:\.[0-9]+)*(?:[–-][0-9.]+)?)+)")
sections = {}
for name in ("fpfs", "lensing", "service", "simulation"):
    found = set()
    try:
        text = open(f"docs/design/{name}.md", encoding="utf-8").read()
    except OSError:
        text = ""
    for m in HEADING.finditer(text):
        found.add(m.group(1))
        if m.group(2):  # "12–13" or "7.2–7.3": every number in between
            lo, hi = m.group(1).split("."), m.group(2).split(".")
            for k in range(int(lo[-1]), int(hi[-1]) + 1):
                found.add(".".join(lo[:-1] + [str(k)]))
    sections[name] = found
missing = []
for path in paths:
    if path == SELF or path.startswith("tests/data/") or not os.path.isfile(path):
        continue
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except UnicodeDecodeError:
        continue
    for m in CITED.finditer(text):
        for sec in re.findall(r"§([0-9]+(?:\.[0-9]+)*)", m.group(2)):
            if sec not in sections[m.group(1)]:
                line = text.count("\n", 0, m.start()) + 1
                missing.append(f"{path}:{line}: {m.group(1)}.md §{sec} has no heading in docs/design/{m.group(1)}.md")
for text in missing:
    print("cite-design-docs: " + text, file=sys.stderr)
sys.exit(1 if MODE == "check" and (changed or missing) else 0)
PY
)
git ls-files -z | /usr/bin/python3 -c "$script" "$mode"
