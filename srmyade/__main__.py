from srmyade.cli import main

raise SystemExit(main())
