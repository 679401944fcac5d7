"""Serve the lab: python server.py [--host 127.0.0.1] [--port 8080] [--lesson ID] [--runs-dir runs]"""

from lab.ui.serve import main

if __name__ == "__main__":
    raise SystemExit(main())
