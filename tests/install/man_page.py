#!/usr/bin/env python3
"""man_page.py FURROW MAN_PAGE SOURCE_DIR: docs/furrow.1 is complete and clean. Every command and
action that `furrow --help` lists has its section (.SS "furrow CMD"), naming each of its long
options; FILES names the service's files; ENVIRONMENT names every FURROW_* variable the code
reads (grep for getenv) and CREDENTIALS_DIRECTORY; groff -ww reports nothing."""
import os, re, subprocess, sys

exe, man, src = sys.argv[1:]
page = open(man, encoding="utf-8").read()
problems = []


def help_of(path):
    return subprocess.run([exe] + path + ["--help"], capture_output=True, text=True, check=True).stdout


def listed(text, heading):
    out, on = [], False
    for line in text.splitlines():
        if line.endswith(":") and not line.startswith(" "):
            on = line == heading + ":"
            continue
        if on and line.startswith("  ") and not line.startswith("   "):
            out.append(line.split()[0])
    return out


def section(title):
    m = re.search(r'^\.SS "%s"\n(.*?)(?=^\.S[SH] )' % re.escape(title), page, flags=re.S | re.M)
    return m.group(1) if m else None


def check(path):
    text = help_of(path)
    title = "furrow " + " ".join(path)
    body = section(title)
    if body is None:
        problems.append("no section .SS \"%s\"" % title)
    else:
        plain = body.replace("\\-", "-")
        for opt in listed(text, "Options"):
            for name in opt.split(","):
                if name.startswith("--") and name != "--help" and not re.search(r"(?<![\w-])%s(?![\w-])" % re.escape(name), plain):
                    problems.append("%s: %s not in its section" % (title, name))
    for sub in listed(text, "Subcommands"):
        check(path + [sub])


for cmd in listed(help_of([]), "Subcommands"):
    check([cmd])


def sh(name):
    m = re.search(r"^\.SH %s\n(.*?)(?=^\.SH )" % name, page, flags=re.S | re.M)
    return m.group(1).replace("\\-", "-") if m else ""


for f in ("/etc/default/furrow", "/etc/furrow/serve.json", "/var/lib/furrow", "/etc/credstore/furrow-api-token",
          "/usr/lib/systemd/system/furrow.service", "/usr/lib/sysusers.d/furrow.conf"):
    if f not in sh("FILES"):
        problems.append("FILES does not name " + f)
variables = {"CREDENTIALS_DIRECTORY", "FURROW_TOKEN", "FURROW_INFLUX_TOKEN"}
for dirpath, dirs, files in os.walk(src):
    dirs[:] = [d for d in dirs if d not in ("build", "tests", "fuzz", "bench", ".git")]
    for f in files:
        if f.endswith((".cpp", ".hpp")):
            variables |= set(re.findall(r'getenv\("(FURROW_\w+)"\)', open(os.path.join(dirpath, f), encoding="utf-8").read()))
env = sh("ENVIRONMENT")
for v in sorted(variables):
    if not re.search(r"^\.BR? .*\b%s\b" % v, env, flags=re.M):
        problems.append("ENVIRONMENT does not name " + v)
service = sh("SERVICE")
for needle in ("furrow.service", "/var/lib/furrow", "LoadCredential=furrow-api-token", "journalctl -u furrow"):
    if needle not in service:
        problems.append("SERVICE does not say " + needle)
warnings = subprocess.run(["groff", "-man", "-ww", "-z", man], capture_output=True, text=True).stderr
if warnings.strip():
    problems.append("groff -ww: " + warnings.strip())
if problems:
    print("FAIL:\n  " + "\n  ".join(problems))
    sys.exit(1)
print("man page: %d sections, %d variables, groff clean" % (page.count('\n.SS "furrow '), len(variables)))
