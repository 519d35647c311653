"""The other end of `mocapd --output vmc:`: an OSC decoder independent of mocapd's encoder (liblo,
through Debian's python3-liblo). Listens on a free UDP port of 127.0.0.1 and prints it as the first
line; then, per bundle received, one line "bundle" followed by one line per message: address, type
tags and arguments, tab-separated, floats with 9 significant digits (a float32 exactly). Stops after
COUNT bundles or IDLE_S seconds without one, and prints "end N" (N the bundles received).

usage: vmc_receive.py COUNT [IDLE_S]
"""
import sys
import time

try:
    import liblo
except ImportError:
    print("vmc_receive.py: python3-liblo is missing (bash scripts/setup-debian.sh installs it)", flush=True)
    sys.exit(3)


def main():
    count = int(sys.argv[1])
    idle_s = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
    server = liblo.Server()  # a free port
    bundles = []
    current = []

    def start(_timetag, _user):
        current.clear()

    def end(_user):
        bundles.append(list(current))

    def message(path, args, types, _src):
        current.append((path, types, args))

    server.add_bundle_handlers(start, end)
    server.add_method(None, None, message)
    print(server.port, flush=True)
    last = time.monotonic()
    printed = 0
    while printed < count and time.monotonic() - last < idle_s:
        if server.recv(100):
            last = time.monotonic()
        while printed < len(bundles):
            print("bundle")
            for path, types, args in bundles[printed]:
                text = ["%.9g" % a if isinstance(a, float) else str(a) for a in args]
                print("\t".join([path, types] + text))
            printed += 1
    print("end %d" % printed, flush=True)


main()
