<#
.SYNOPSIS
Installs (or removes) the cubexr OpenXR API layer XR_APILAYER_CUBEXR_instrumented_cube on Windows.

.DESCRIPTION
Copies the layer's DLL into an install folder, writes its manifest next to it (the template from
manifest/ with the DLL's absolute path) and registers the manifest where the Khronos loader looks
for implicit layers on Windows: a DWORD value 0 (0 = enabled), named by the manifest's full path,
under
    HKCU\SOFTWARE\Khronos\OpenXR\1\ApiLayers\Implicit   (-User, the default)
    HKLM\SOFTWARE\Khronos\OpenXR\1\ApiLayers\Implicit   (-System, needs an elevated PowerShell)
in the 64-bit registry view (the layer is a 64-bit DLL; 32-bit applications read WOW6432Node and
cannot load it anyway). Every file and the registry value are listed in an install record, so
that -Uninstall removes exactly those; the user's configuration is kept.

The layer is implicit: applications get it while CUBEXR_LAYER_ENABLE=1 is set in their
environment, never while CUBEXR_LAYER_DISABLE=1 is.

.PARAMETER User
Install for the current user (default): %LOCALAPPDATA%\cubexr\layer, HKCU.

.PARAMETER System
Install for every user: -Prefix (default %ProgramFiles%\cubexr\layer), HKLM.

.PARAMETER BuildDir
The build directory holding driver\XR_APILAYER_CUBEXR_instrumented_cube.dll (default: build\release
of the repository holding this script). Not needed when the script runs from an installed tree
(<prefix>\share\cubexr\install.ps1).

.PARAMETER Prefix
The -System install folder.

.PARAMETER Uninstall
Remove what an earlier install put there (the configuration stays).

.PARAMETER DryRun
Print what would be done, change nothing.

.EXAMPLE
powershell -ExecutionPolicy Bypass -File installer\windows\install.ps1 -BuildDir build\release
#>
[CmdletBinding()]
param(
  [switch]$User,
  [switch]$System,
  [string]$BuildDir,
  [string]$Prefix,
  [switch]$Uninstall,
  [switch]$DryRun
)

Set-StrictMode -Version Latest
$ErrorActionPreference = 'Stop'

$LayerName = 'XR_APILAYER_CUBEXR_instrumented_cube'
$TemplateFile = "$LayerName.json.in"
$ManifestFile = "$LayerName.json"
$RecordFile = 'install-record.txt'
$ImplicitSubkey = 'SOFTWARE\Khronos\OpenXR\1\ApiLayers\Implicit'
$BuildHint = 'cmake --preset release && cmake --build --preset release'

function Fail([string]$Message) {
  [Console]::Error.WriteLine("install.ps1: error: $Message")
  exit 1
}

function Note([string]$Message) { Write-Host "install.ps1: $Message" }

if ($User -and $System) { Fail '-User and -System exclude each other' }
if ($Prefix -and -not $System) { Fail '-Prefix applies to -System only' }
$Mode = if ($System) { 'System' } else { 'User' }

# ---- destinations -----------------------------------------------------------------------------
if ($System) {
  if (-not $Prefix) { $Prefix = Join-Path $env:ProgramFiles 'cubexr\layer' }
  $DestDir = [System.IO.Path]::GetFullPath($Prefix)
  $Hive = [Microsoft.Win32.RegistryHive]::LocalMachine
} else {
  if (-not $env:LOCALAPPDATA) { Fail 'LOCALAPPDATA is not set: cannot tell where the user''s files go' }
  $DestDir = Join-Path $env:LOCALAPPDATA 'cubexr\layer'
  $Hive = [Microsoft.Win32.RegistryHive]::CurrentUser
}
$DestManifest = Join-Path $DestDir $ManifestFile
$Record = Join-Path $DestDir $RecordFile
$HiveName = if ($System) { 'HKLM' } else { 'HKCU' }

# The layer looks for $CUBEXR_CONFIG, then $XDG_CONFIG_HOME\cubexr\config.json, then
# $HOME\.config\cubexr\config.json (driver/layer_activation.cpp).
$ConfigHome = Join-Path $env:USERPROFILE '.config'
if ($env:HOME) { $ConfigHome = Join-Path $env:HOME '.config' }
if ($env:XDG_CONFIG_HOME) { $ConfigHome = $env:XDG_CONFIG_HOME }
$ConfigPath = Join-Path $ConfigHome 'cubexr\config.json'

if ($System -and -not $DryRun) {
  $principal = New-Object Security.Principal.WindowsPrincipal([Security.Principal.WindowsIdentity]::GetCurrent())
  if (-not $principal.IsInRole([Security.Principal.WindowsBuiltInRole]::Administrator)) {
    Fail "-System writes to $DestDir and HKLM, which needs administrator rights: run it from an elevated PowerShell, or install for yourself with -User"
  }
}

function Open-ImplicitKey([bool]$Writable) {
  $view = [Microsoft.Win32.RegistryView]::Default
  if ([Environment]::Is64BitOperatingSystem) { $view = [Microsoft.Win32.RegistryView]::Registry64 }
  $base = [Microsoft.Win32.RegistryKey]::OpenBaseKey($Hive, $view)
  if ($Writable) { return $base.CreateSubKey($ImplicitSubkey) }
  return $base.OpenSubKey($ImplicitSubkey)
}

function Read-Record {
  if (Test-Path -LiteralPath $Record) {
    return @(Get-Content -LiteralPath $Record | Where-Object { $_ -and -not $_.StartsWith('#') })
  }
  return @()
}

# ---- uninstall --------------------------------------------------------------------------------
if ($Uninstall) {
  $entries = @(Read-Record)
  if ($entries.Count -eq 0) {
    # No record: only our manifest's registration and our two files, if they are there.
    $entries = @("registry`t$DestManifest", "file`t$DestManifest")
    foreach ($dll in @("$LayerName.dll", "lib$LayerName.dll")) { $entries += "file`t$(Join-Path $DestDir $dll)" }
  }
  $removed = 0
  foreach ($entry in $entries) {
    $kind, $path = $entry -split "`t", 2
    if ($kind -eq 'registry') {
      $key = Open-ImplicitKey $false
      if ($key -and ($null -ne $key.GetValue($path))) {
        if ($DryRun) {
          Note "would remove the registry value $HiveName\$ImplicitSubkey\$path"
        } else {
          $key = Open-ImplicitKey $true
          $key.DeleteValue($path, $false)
          Note "unregistered $path ($HiveName\$ImplicitSubkey)"
        }
        $removed++
      }
    } elseif ($kind -eq 'file' -and (Test-Path -LiteralPath $path)) {
      if ($DryRun) { Note "would remove $path" } else { Remove-Item -LiteralPath $path -Force; Note "removed $path" }
      $removed++
    }
  }
  if (-not $DryRun) {
    if (Test-Path -LiteralPath $Record) { Remove-Item -LiteralPath $Record -Force }
    if ((Test-Path -LiteralPath $DestDir) -and -not (Get-ChildItem -LiteralPath $DestDir -Force)) {
      Remove-Item -LiteralPath $DestDir -Force
      $parent = Split-Path -Parent $DestDir
      if ((Split-Path -Leaf $parent) -eq 'cubexr' -and -not (Get-ChildItem -LiteralPath $parent -Force)) {
        Remove-Item -LiteralPath $parent -Force
      }
    }
  }
  if ($removed -eq 0) { Note "nothing to uninstall: no cubexr layer installed by this script for $Mode ($DestManifest)" }
  if (Test-Path -LiteralPath $ConfigPath) {
    Note "kept your configuration: $ConfigPath (delete it by hand if you no longer want it)"
  }
  exit 0
}

# ---- sources ----------------------------------------------------------------------------------
function Get-ManifestVersion([string]$Path) {
  if (-not (Test-Path -LiteralPath $Path)) { return $null }
  $m = [regex]::Match((Get-Content -LiteralPath $Path -Raw), '"implementation_version"\s*:\s*"([^"]*)"')
  if ($m.Success) { return $m.Groups[1].Value }
  return $null
}

function Find-Dll([string[]]$Folders) {
  foreach ($folder in $Folders) {
    foreach ($name in @("$LayerName.dll", "lib$LayerName.dll")) {
      $candidate = Join-Path $folder $name
      if (Test-Path -LiteralPath $candidate) { return (Resolve-Path -LiteralPath $candidate).Path }
    }
  }
  return $null
}

$ScriptDir = $PSScriptRoot
if (-not $BuildDir -and (Test-Path -LiteralPath (Join-Path $ScriptDir $TemplateFile))) {
  # An installed tree: <prefix>\share\cubexr\install.ps1 next to the template; the DLL in
  # <prefix>\bin or <prefix>\lib\cubexr; the tree's manifest gives the version.
  $tree = Split-Path -Parent (Split-Path -Parent $ScriptDir)
  $SrcDll = Find-Dll @((Join-Path $tree 'bin'), (Join-Path $tree 'lib\cubexr'))
  if (-not $SrcDll) { Fail "no $LayerName.dll under $tree\bin or $tree\lib\cubexr: this installed tree is incomplete (or pass -BuildDir)" }
  $SrcTemplate = Join-Path $ScriptDir $TemplateFile
  $SrcConfig = Join-Path $ScriptDir 'config-default.json'
  $versionManifest = Join-Path $tree "share\openxr\1\api_layers\implicit.d\$ManifestFile"
} else {
  $repo = Split-Path -Parent (Split-Path -Parent $ScriptDir)
  if (-not $BuildDir) {
    if (-not (Test-Path -LiteralPath (Join-Path $repo "manifest\$TemplateFile"))) {
      Fail 'cannot tell where the layer is: run this script from the repository (installer\windows\install.ps1) or pass -BuildDir DIR'
    }
    $BuildDir = Join-Path $repo 'build\release'
  }
  if (-not (Test-Path -LiteralPath $BuildDir)) { Fail "no build directory ${BuildDir}: build it with: $BuildHint (or pass -BuildDir DIR)" }
  $BuildDir = (Resolve-Path -LiteralPath $BuildDir).Path
  $driver = Join-Path $BuildDir 'driver'
  # Single-configuration generators (Ninja) put the DLL in driver\, Visual Studio in driver\<config>\.
  $SrcDll = Find-Dll @($driver, (Join-Path $driver 'Release'), (Join-Path $driver 'RelWithDebInfo'), (Join-Path $driver 'Debug'))
  if (-not $SrcDll) { Fail "no layer DLL ($LayerName.dll) in ${driver}: build it with: $BuildHint (or pass -BuildDir DIR)" }
  # The sources that build was configured from, falling back to the repository of this script.
  $sourceRoot = $repo
  $cache = Join-Path $BuildDir 'CMakeCache.txt'
  if (Test-Path -LiteralPath $cache) {
    $line = Select-String -LiteralPath $cache -Pattern '^CMAKE_HOME_DIRECTORY:INTERNAL=(.*)$' | Select-Object -First 1
    if ($line -and (Test-Path -LiteralPath $line.Matches[0].Groups[1].Value)) { $sourceRoot = $line.Matches[0].Groups[1].Value }
  }
  $SrcTemplate = Join-Path $sourceRoot "manifest\$TemplateFile"
  $SrcConfig = Join-Path $sourceRoot 'manifest\config-default.json'
  $versionManifest = Join-Path $driver "manifest\explicit.d\$ManifestFile"
}
if (-not (Test-Path -LiteralPath $SrcTemplate)) { Fail "no manifest template $SrcTemplate" }
$Version = Get-ManifestVersion $versionManifest
if (-not $Version) { Fail "no implementation_version in $versionManifest (written when the build is configured): configure it with: $BuildHint" }

# ---- install ----------------------------------------------------------------------------------
$DestDll = Join-Path $DestDir (Split-Path -Leaf $SrcDll)
# JSON string escaping of the path: backslashes and quotes (String.Replace is literal).
$jsonPath = $DestDll.Replace('\', '\\').Replace('"', '\"')
$manifest = (Get-Content -LiteralPath $SrcTemplate -Raw).Replace('@CUBEXR_LAYER_LIBRARY_PATH@', $jsonPath).Replace('@CUBEXR_LAYER_IMPLEMENTATION_VERSION@', $Version)
$leftover = [regex]::Match($manifest, '@[A-Z_]+@')
if ($leftover.Success) { Fail "the manifest template $SrcTemplate has a placeholder this script does not fill: $($leftover.Value)" }

$entries = [System.Collections.Generic.List[string]]::new()
foreach ($e in (Read-Record)) { if (-not $entries.Contains($e)) { $entries.Add($e) } }
foreach ($e in @("file`t$DestDll", "file`t$DestManifest", "registry`t$DestManifest")) {
  if (-not $entries.Contains($e)) { $entries.Add($e) }
}

if ($DryRun) {
  Note "would copy $SrcDll to $DestDll"
  Note "would write $DestManifest"
  Note "would register $DestManifest as DWORD 0 under $HiveName\$ImplicitSubkey"
} else {
  New-Item -ItemType Directory -Force -Path $DestDir | Out-Null
  # Through a temporary file and a rename, so a half-written DLL is never in place.
  $tmp = "$DestDll.tmp"
  Copy-Item -LiteralPath $SrcDll -Destination $tmp -Force
  Move-Item -LiteralPath $tmp -Destination $DestDll -Force
  Note "installed $DestDll"
  # BOM-less UTF-8: the loader's JSON reader rejects a byte order mark.
  $utf8 = New-Object System.Text.UTF8Encoding($false)
  [System.IO.File]::WriteAllText($DestManifest, $manifest, $utf8)
  Note "installed $DestManifest"
  $key = Open-ImplicitKey $true
  $key.SetValue($DestManifest, 0, [Microsoft.Win32.RegistryValueKind]::DWord)
  Note "registered $DestManifest under $HiveName\$ImplicitSubkey (DWORD 0 = enabled)"
  $lines = @('# Written by cubexr installer\windows\install.ps1; read by install.ps1 -Uninstall.') + $entries
  [System.IO.File]::WriteAllLines($Record, [string[]]$lines, $utf8)
}

if (-not $System) {
  if (Test-Path -LiteralPath $ConfigPath) {
    Note "kept the existing configuration: $ConfigPath"
  } elseif (-not (Test-Path -LiteralPath $SrcConfig)) {
    Note "no default configuration ($SrcConfig) in this tree: skipped; the layer passes everything through until $ConfigPath exists"
  } elseif ($DryRun) {
    Note "would copy the default configuration to $ConfigPath"
  } else {
    New-Item -ItemType Directory -Force -Path (Split-Path -Parent $ConfigPath) | Out-Null
    Copy-Item -LiteralPath $SrcConfig -Destination $ConfigPath
    Note "default configuration: $ConfigPath (edit it: device, camera, hand)"
  }
  if (-not $env:XDG_CONFIG_HOME -and -not $env:HOME -and -not $env:CUBEXR_CONFIG) {
    Note "the layer finds its configuration through CUBEXR_CONFIG, XDG_CONFIG_HOME or HOME, none of which is set: set it once with [Environment]::SetEnvironmentVariable('CUBEXR_CONFIG', '$ConfigPath', 'User')"
  }
}

if ($DryRun) {
  Note 'dry run: nothing was changed'
} else {
  Note "done: $LayerName for $Mode. OpenXR applications load it while CUBEXR_LAYER_ENABLE=1 is set; remove it with: $PSCommandPath -Uninstall$(if ($System) { ' -System' })$(if ($Prefix) { " -Prefix `"$Prefix`"" })"
}
