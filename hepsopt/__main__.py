"""``python -m hepsopt``."""

import signal
import sys

if __name__ == "__main__":  # not when a spawned worker process imports this module
    try:
        from .cli import main

        code = main()
    except KeyboardInterrupt:  # Ctrl-C during the imports, before main() handles it itself
        print("hepsopt: interrupted", file=sys.stderr)
        code = 130
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the work is done: a late Ctrl-C does not change the exit code
    sys.exit(code)
