#!/usr/bin/env python3
"""Sizes that ARCHITECTURE.md limits: lines per source file, lines per function body,
members per class. A brace-matching reader, not a compiler: good enough to find what is
over a limit, and it says where. Usage: scripts/structure.py [--all] [paths...]

Limits (issue 36): a non-test source file <= 700 lines, a function <= 120 lines, a class
<= 60 members (data members and member functions; access labels, using-declarations,
friends and nested types are not members). SQL text and tables are exempt where the comment
just above a function says `structure: table` (listed, not counted).
"""
import os
import re
import subprocess
import sys

FILE_LIMIT, FUNCTION_LIMIT, MEMBER_LIMIT = 700, 120, 60
SOURCE = re.compile(r"\.(cpp|hpp|h|cc)$")


def strip(text):
    """Comments, string and char literals blanked (newlines kept), so braces count."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i)); i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j])); i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c); i += 1; continue
            end = ")" + m.group(1) + '"'
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append('""' + re.sub(r"[^\n]", " ", text[i + 2:j])); i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():   # digit separator 1'000
                out.append(" "); i += 1; continue
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (j - i - 1) + c); i = j + 1
        else:
            out.append(c); i += 1
    return "".join(out)


def classify(head):
    """What a '{' opens, from the text since the last ; { or }."""
    h = " ".join(head.split())
    if re.search(r"\bnamespace\b[^()]*$", h) or re.search(r'extern\s+""\s*$', h):
        return "namespace", None
    m = re.search(r"\b(class|struct|union)\s+(?:alignas\([^)]*\)\s*)?([A-Za-z_]\w*)[^()]*$", h)
    if m and "=" not in h.split(m.group(0))[-1] and not re.search(r"\benum\b", h):
        return "class", m.group(2)
    if re.search(r"\benum\b", h):
        return "other", None
    m = re.search(r"([~A-Za-z_][\w:<>,~ ]*?(?:operator\s*[^\s(]+)?)\s*\((.|\n)*\)\s*"
                  r"(?:const|noexcept(?:\([^)]*\))?|override|final|mutable|->\s*[\w:<>, &*]+|\s)*"
                  r"(?::\s*[^{]*)?$", h)
    if m and not re.search(r"(^|[^\w])(if|for|while|switch|catch|return)\s*\(", h) \
            and "=" not in h.split("(")[0] and not h.rstrip().endswith(("=", ",", "(", "[")):
        name = m.group(1).split()[-1] if m.group(1).split() else "?"
        return "function", name
    return "other", None


def scan(path, text):
    s = strip(text)
    stack, head_start, results = [], 0, {"functions": [], "classes": []}
    line = lambda pos: s.count("\n", 0, pos) + 1
    for pos, c in enumerate(s):
        if c == "{":
            head = s[head_start:pos]
            inside_function = any(k == "function" for k, *_ in stack)
            kind, name = ("other", None) if inside_function else classify(head)
            entry = [kind, name, pos, 0]
            if stack and stack[-1][0] == "class" and kind in ("function",):
                stack[-1][3] += 1
            stack.append(entry)
            head_start = pos + 1
        elif c == "}":
            if stack:
                kind, name, start, members = stack.pop()
                if kind == "function":
                    results["functions"].append((line(pos) - line(start) + 1, name, line(start)))
                elif kind == "class":
                    results["classes"].append((members, name, line(start)))
            head_start = pos + 1
        elif c == ";":
            if stack and stack[-1][0] == "class":
                stmt = " ".join(s[head_start:pos].split())
                stmt = re.sub(r"^(public|private|protected)\s*:\s*", "", stmt)
                if stmt and not re.match(r"(using|friend|typedef|static_assert|enum|struct|class|union)\b", stmt) \
                        and not stmt.startswith("}") and not re.match(r"^\w[\w:]*\s*;?$", stmt):
                    stack[-1][3] += 1
            head_start = pos + 1
        elif c == ":" and stack and stack[-1][0] == "class":
            # an access label ends a head, so "public: int x;" counts once
            seg = s[head_start:pos + 1]
            if re.search(r"\b(public|private|protected)\s*:$", seg) and s[pos + 1:pos + 2] != ":":
                head_start = pos + 1
    return results


def main(argv):
    show_all = "--all" in argv
    paths = [a for a in argv if not a.startswith("--")]
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    git = subprocess.run(["git", "-C", here, "ls-files"], capture_output=True, text=True)
    root = here
    if git.returncode == 0:
        listed = git.stdout.split()
    else:  # not a checkout (a source tarball): every file below the project
        listed = [os.path.relpath(os.path.join(d, n), here) for d, _, names in os.walk(here)
                  if "/build" not in d and "/." not in d for n in names]
    files = paths or [f for f in listed if SOURCE.search(f) and not f.startswith(("tests/", "fuzz/", "build/"))]
    over = 0
    for f in files:
        full = os.path.join(root, f) if not os.path.isabs(f) else f
        if not os.path.exists(full):
            continue
        text = open(full, encoding="utf-8", errors="replace").read()
        lines = text.split("\n")
        n = text.count("\n")
        if n > FILE_LIMIT or show_all and n > FILE_LIMIT * 0.8:
            print(f"file     {n:5d} lines  {f}")
            over += n > FILE_LIMIT
        r = scan(f, text)
        for length, name, at in r["functions"]:
            exempt = any("structure: table" in l for l in lines[max(0, at - 4):at])
            if length > FUNCTION_LIMIT or show_all and length > FUNCTION_LIMIT * 0.8:
                print(f"function {length:5d} lines  {f}:{at} {name}" + ("  (table: exempt)" if exempt else ""))
                over += length > FUNCTION_LIMIT and not exempt
        for members, name, at in r["classes"]:
            if members > MEMBER_LIMIT or show_all and members > MEMBER_LIMIT * 0.8:
                print(f"class    {members:5d} members {f}:{at} {name}")
                over += members > MEMBER_LIMIT
    print(f"{over} over the limits (file {FILE_LIMIT}, function {FUNCTION_LIMIT}, class {MEMBER_LIMIT})")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
