from vdc_compose.cli import main

main()
