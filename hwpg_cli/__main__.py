from hwpg_cli.cli.main import main

main()
