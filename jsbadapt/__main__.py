import sys

from .cli import main

if __name__ == "__main__":      # and not when a worker process re-imports this module
    sys.exit(main())
