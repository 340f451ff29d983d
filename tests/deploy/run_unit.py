#!/usr/bin/env python3
"""Starts an installed ZeroCast service the way systemd would, for a test on a host whose init
is not systemd: from the unit's own [Service] lines, unchanged.

  run_unit.py UNIT --uid UID --runtime DIR --cache-root DIR

As root it does what systemd does before ExecStart= for the settings our units use, and fails
on any other it would have to honour:
  Environment=, EnvironmentFile=[-]   the environment, the file overriding the assignments
  LoadCredential=ID:PATH              PATH copied to DIR/credentials/ID, owned by UID, mode 0400,
                                      in a directory only UID can read ($CREDENTIALS_DIRECTORY)
  CacheDirectory=NAME                 CACHE_ROOT/NAME owned by UID ($CACHE_DIRECTORY)
  DynamicUser=yes                     UID (with no passwd entry) and its own group, no
                                      supplementary groups, no new privileges (setpriv)
then expands ExecStart= (specifiers %d, %C, %%; ${VAR} inside a word, $VAR as a whole word
split on whitespace) and executes it in / with that environment, keeping this process id.
The sandboxing settings (ProtectSystem=, PrivateTmp=, ...) are not emulated.
"""
import argparse
import os
import re
import shlex
import shutil
import sys

HANDLED = {
    "Environment", "EnvironmentFile", "LoadCredential", "ExecStart", "CacheDirectory",
    "DynamicUser",
}
# What one start of a simple service need not honour: restarts, priorities, limits and the
# sandboxing, which does not change what the program is asked to do.
NOT_EMULATED = {
    "Type", "Restart", "RestartSec", "RestartPreventExitStatus", "Nice", "LimitNOFILE",
    "ProtectSystem", "ProtectHome", "PrivateTmp", "PrivateDevices", "NoNewPrivileges",
    "ProtectKernelTunables", "ProtectKernelModules", "ProtectControlGroups",
    "RestrictAddressFamilies", "RestrictNamespaces", "LockPersonality", "MemoryDenyWriteExecute",
    "SystemCallArchitectures", "CapabilityBoundingSet",
}


def fail(message):
    print(f"run_unit: {message}", file=sys.stderr)
    sys.exit(1)


def service_section(path):
    settings = []
    section = None
    with open(path) as f:
        for raw in f:
            line = raw.strip()
            if not line or line[0] in "#;":
                continue
            if line.startswith("[") and line.endswith("]"):
                section = line[1:-1]
                continue
            if line.endswith("\\"):
                fail(f"{path}: continued lines are not handled")
            key, sep, value = line.partition("=")
            if not sep:
                fail(f"{path}: not KEY=VALUE: {line}")
            if section == "Service":
                settings.append((key.strip(), value.strip()))
    return settings


def parse_assignments(text, where):
    out = {}
    for word in shlex.split(text):
        name, sep, value = word.partition("=")
        if not sep or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            fail(f"{where}: not NAME=VALUE: {word}")
        out[name] = value
    return out


def read_environment_file(path):
    """KEY=VALUE lines as systemd reads them: the value is the rest of the line, stripped;
    a value in quotes loses them (and, in double quotes, the backslash escapes)."""
    out = {}
    with open(path) as f:
        for number, raw in enumerate(f, 1):
            line = raw.strip()
            if not line or line[0] in "#;":
                continue
            name, sep, value = line.partition("=")
            name, value = name.strip(), value.strip()
            if not sep or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
                fail(f"{path}:{number}: not NAME=VALUE: {line}")
            if len(value) >= 2 and value[0] == value[-1] == "'":
                value = value[1:-1]
            elif len(value) >= 2 and value[0] == value[-1] == '"':
                value = re.sub(r'\\(.)', r"\1", value[1:-1])
            out[name] = value
    return out


def expand_specifiers(word, specifiers):
    def one(match):
        letter = match.group(1)
        if letter not in specifiers:
            fail(f"specifier %{letter} is not emulated")
        return specifiers[letter]
    return re.sub(r"%(.)", one, word)


def expand_variables(words, env):
    argv = []
    for word in words:
        whole = re.fullmatch(r"\$([A-Za-z_][A-Za-z0-9_]*)", word)
        if whole:
            argv.extend(env.get(whole.group(1), "").split())
            continue
        argv.append(re.sub(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}",
                           lambda m: env.get(m.group(1), ""), word))
    return argv


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("unit")
    parser.add_argument("--uid", type=int, required=True)
    parser.add_argument("--runtime", required=True, help="stands for /run/credentials/UNIT/..")
    parser.add_argument("--cache-root", required=True, help="stands for /var/cache")
    args = parser.parse_args()
    if os.geteuid() != 0:
        fail("must run as root, as systemd does")

    env = {"PATH": "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"}
    files = []
    credentials = []
    exec_start = None
    cache_directory = None
    dynamic_user = False
    for key, value in service_section(args.unit):
        if key in NOT_EMULATED:
            continue
        if key not in HANDLED:
            fail(f"{args.unit}: {key}= is not emulated")
        if key == "Environment":
            env.update(parse_assignments(value, f"{args.unit}: Environment="))
        elif key == "EnvironmentFile":
            files.append(value)
        elif key == "LoadCredential":
            ident, sep, source = value.partition(":")
            if not sep or "/" in ident:
                fail(f"{args.unit}: LoadCredential={value} is not ID:PATH")
            credentials.append((ident, source))
        elif key == "ExecStart":
            if exec_start is not None:
                fail(f"{args.unit}: more than one ExecStart=")
            exec_start = value
        elif key == "CacheDirectory":
            cache_directory = value
        elif key == "DynamicUser":
            dynamic_user = value in ("yes", "true", "1", "on")
    if exec_start is None:
        fail(f"{args.unit}: no ExecStart=")
    if not dynamic_user:
        fail(f"{args.unit}: only DynamicUser=yes services are emulated")
    for name in files:
        optional = name.startswith("-")
        path = name[1:] if optional else name
        if os.path.exists(path):
            env.update(read_environment_file(path))
        elif not optional:
            fail(f"EnvironmentFile={path} does not exist")

    uid = args.uid
    specifiers = {"%": "%", "C": args.cache_root}
    credentials_dir = os.path.join(args.runtime, "credentials")
    if credentials:
        os.makedirs(credentials_dir)
        for ident, source in credentials:
            target = os.path.join(credentials_dir, ident)
            try:
                shutil.copyfile(source, target)
            except OSError as e:
                print(f"run_unit: LoadCredential={ident}:{source}: {e}", file=sys.stderr)
                sys.exit(243)  # systemd's EXIT_CREDENTIALS
            os.chown(target, uid, uid)
            os.chmod(target, 0o400)
        os.chown(credentials_dir, uid, uid)
        os.chmod(credentials_dir, 0o500)
        env["CREDENTIALS_DIRECTORY"] = credentials_dir
        specifiers["d"] = credentials_dir
    if cache_directory:
        path = os.path.join(args.cache_root, cache_directory)
        os.makedirs(path, exist_ok=True)
        os.chown(path, uid, uid)
        os.chmod(path, 0o700)
        env["CACHE_DIRECTORY"] = path

    if any(c in exec_start for c in "\"'\\"):
        fail(f"{args.unit}: quoting in ExecStart= is not emulated")
    words = exec_start.split()
    if words[0][0] in "-@+!:":
        fail(f"{args.unit}: ExecStart= prefixes are not emulated")
    words = [expand_specifiers(w, specifiers) for w in words]
    argv = expand_variables(words, env)
    os.chdir("/")
    setpriv = ["setpriv", f"--reuid={uid}", f"--regid={uid}", "--clear-groups", "--no-new-privs",
               "--"]
    sys.stdout.flush()
    os.execvpe("setpriv", setpriv + argv, env)


if __name__ == "__main__":
    main()
