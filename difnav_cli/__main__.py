from difnav_cli.cli.app import main

main()
