"""``python -m empower_rl <overrides>``: the same command line as ``empower-rl`` (empower_rl.app)."""

from empower_rl.app import cli

if __name__ == "__main__":
    cli()
